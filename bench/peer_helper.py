"""
Bench 12c's helper, run in ../shared/realclients' peers environment (tf2_ros, nav_msgs).

Serves the room (a JSON of its grid) as map_server would (/map_server/map, GetMap), publishes
base_footprint -> base_scan (static) and /initialpose, counts the scans on ``scan`` for the
given seconds, and prints JSON: the scan count, the span of their stamps, the last ranges.
"""

import json
import sys
import time

from geometry_msgs.msg import PoseWithCovarianceStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap
import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan
import tf2_ros


def main(world, seconds):
    """Serve, count, print."""
    rclpy.init()
    node = rclpy.create_node('bench_peer_helper')
    with open(world) as stream:  # the grid as the bench read it (this environment has no PIL)
        grid = json.load(stream)
    msg = OccupancyGrid()
    msg.header.frame_id = 'map'
    msg.info.resolution, msg.info.width, msg.info.height = (grid['resolution'], grid['width'],
                                                            grid['height'])
    msg.info.origin.position.x, msg.info.origin.position.y = grid['origin'][:2]
    msg.info.origin.orientation.w = 1.0
    msg.data = grid['data']

    def on_get_map(request, response):
        response.map = msg
        return response
    node.create_service(GetMap, '/map_server/map', on_get_map)
    static = tf2_ros.StaticTransformBroadcaster(node)
    mount = TransformStamped()
    mount.header.frame_id, mount.child_frame_id = 'base_footprint', 'base_scan'
    mount.transform.rotation.w = 1.0
    static.sendTransform(mount)
    pose = node.create_publisher(PoseWithCovarianceStamped, 'initialpose', 10)
    scans = []
    node.create_subscription(LaserScan, 'scan', scans.append, qos_profile_sensor_data)
    start = time.monotonic()
    while time.monotonic() - start < 3.0:  # the peer takes base -> scan before initialpose
        rclpy.spin_once(node, timeout_sec=0.1)
    while not scans and time.monotonic() - start < 30.0:
        initial = PoseWithCovarianceStamped()
        initial.header.frame_id = 'map'
        initial.pose.pose.orientation.w = 1.0
        pose.publish(initial)
        rclpy.spin_once(node, timeout_sec=0.2)
    del scans[:]
    print(json.dumps({'ready': True}), flush=True)
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        rclpy.spin_once(node, timeout_sec=0.05)
    stamps = [s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in scans]
    last = scans[-1] if scans else None
    print(json.dumps({'scans': len(scans), 'span': (stamps[-1] - stamps[0]) if stamps else 0.0,
                      'ranges': list(last.ranges) if last else [],
                      'angle_min': last.angle_min if last else 0.0,
                      'angle_increment': last.angle_increment if last else 0.0}), flush=True)


if __name__ == '__main__':
    main(sys.argv[1], float(sys.argv[2]))
