"""
A separate process that floods the nodes' inputs with random and malformed messages.

``python fuzzer.py COUNT SEED``: publishes COUNT messages, as fast as it can, spread over
cmd_vel (Twist), cmd_vel_stamped (TwistStamped), initialpose, controller/path and odom, then
prints a JSON line with how many of each it sent.
"""

import json
import math
import random
import sys
import time

NASTY = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 0.0, 1e-300, 1e16]


def number(rng):
    """Return a float that is usually ordinary and often nasty."""
    pick = rng.random()
    if pick < 0.4:
        return rng.gauss(0.0, 1.0)
    if pick < 0.5:
        return rng.uniform(-1e6, 1e6)
    return rng.choice(NASTY)


def frame(rng):
    """Return a frame id: right, wrong, empty or absurd."""
    return rng.choice(['odom', 'odom', 'map', '', 'base_link', '/odom', 'x' * 300])


def main(count, seed):
    """Publish ``count`` messages; print what was sent."""
    import rclpy
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist, TwistStamped
    from nav_msgs.msg import Odometry, Path
    from rclpy.time import Time
    rng = random.Random(seed)
    rclpy.init()
    node = rclpy.create_node('fuzzer')
    pubs = {
        'Twist': node.create_publisher(Twist, 'cmd_vel', 100),
        'TwistStamped': node.create_publisher(TwistStamped, 'stamped/cmd_vel', 100),
        'PoseWithCovarianceStamped': node.create_publisher(
            PoseWithCovarianceStamped, 'initialpose', 100),
        'Path': node.create_publisher(Path, 'controller/path', 100),
        'Odometry': node.create_publisher(Odometry, 'odom', 100),
    }
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and not all(
            p.get_subscription_count() for p in pubs.values()):
        time.sleep(0.05)
    sent = dict.fromkeys(pubs, 0)
    kinds = list(pubs)
    for _ in range(count):
        kind = rng.choices(kinds, weights=[40, 20, 10, 10, 20])[0]
        if kind == 'Twist':
            msg = Twist()
            msg.linear.x, msg.linear.y, msg.angular.z = number(rng), number(rng), number(rng)
            msg.linear.z, msg.angular.x = number(rng), number(rng)
        elif kind == 'TwistStamped':
            msg = TwistStamped()
            msg.header.frame_id = frame(rng)
            stamp = rng.choice([0, rng.randrange(0, 2 ** 62), node.get_clock().now().nanoseconds])
            msg.header.stamp = Time(nanoseconds=stamp).to_msg()
            msg.twist.linear.x, msg.twist.angular.z = number(rng), number(rng)
        elif kind == 'PoseWithCovarianceStamped':
            msg = PoseWithCovarianceStamped()
            msg.header.frame_id = frame(rng)
            p = msg.pose.pose
            p.position.x, p.position.y = number(rng), number(rng)
            p.orientation.x, p.orientation.y = number(rng), number(rng)
            p.orientation.z, p.orientation.w = number(rng), number(rng)
        elif kind == 'Path':
            msg = Path()
            msg.header.frame_id = frame(rng)
            stamps = rng.choice(['zero', 'increasing', 'random'])
            for k in range(rng.choice([0, 1, 2, 3, 10, 60])):
                pose = PoseStamped()
                pose.header.frame_id = rng.choice([msg.header.frame_id, '', frame(rng)])
                ns = {'zero': 0, 'increasing': k * 10 ** 8,
                      'random': rng.randrange(0, 10 ** 12)}[stamps]
                pose.header.stamp = Time(nanoseconds=ns).to_msg()
                pose.pose.position.x, pose.pose.position.y = number(rng), number(rng)
                pose.pose.orientation.z, pose.pose.orientation.w = number(rng), number(rng)
                msg.poses.append(pose)
        else:
            msg = Odometry()
            msg.header.frame_id = frame(rng)
            msg.child_frame_id = 'fuzz'  # so watchers can tell it from the nodes' own
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.pose.pose.position.x, msg.pose.pose.position.y = number(rng), number(rng)
            msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = number(rng), number(rng)
            msg.twist.twist.linear.x, msg.twist.twist.angular.z = number(rng), number(rng)
        pubs[kind].publish(msg)
        sent[kind] += 1
    time.sleep(0.5)
    node.destroy_node()
    rclpy.try_shutdown()
    print(json.dumps(sent))


if __name__ == '__main__':
    main(int(sys.argv[1]), int(sys.argv[2]))
