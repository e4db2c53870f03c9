"""The kit in a world: a user node that stops by its scan, one that hits a wall; repeatable."""

from geometry_msgs.msg import Twist, Vector3
from mobile_robot_kinematics.testing import SimWorld
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan


ROOM = 'package://mobile_robot_kinematics/worlds/room.yaml'


class Bumper(Node):
    """A user node: drive ahead at 0.5 m/s until the beams ahead read under 0.5 m."""

    def __init__(self, **kwargs):
        """Subscribe scan (sensor-data QoS), publish cmd_vel on each scan."""
        super().__init__('bumper', **kwargs)
        self.pub = self.create_publisher(Twist, 'cmd_vel', 10)
        self.create_subscription(LaserScan, 'scan', self.on_scan, qos_profile_sensor_data)
        self.scans = 0

    def on_scan(self, msg):
        """Stop when anything within +-0.2 rad is nearer than 0.5 m."""
        self.scans += 1
        angles = msg.angle_min + msg.angle_increment * np.arange(len(msg.ranges))
        ahead = np.asarray(msg.ranges)[np.abs(angles) < 0.2]
        speed = 0.0 if ahead.min() < 0.5 else 0.5
        self.pub.publish(Twist(linear=Vector3(x=speed)))


class Rammer(Node):
    """A user node that drives at 1 m/s whatever it sees."""

    def __init__(self, **kwargs):
        """Publish cmd_vel every 0.1 s."""
        super().__init__('rammer', **kwargs)
        self.pub = self.create_publisher(Twist, 'cmd_vel', 10)
        self.create_timer(0.1, lambda: self.pub.publish(Twist(linear=Vector3(x=1.0))))


def run(context, executor, node_class, seconds=12.0):
    """Run one robot in the room with a user node; return (robot, user node, world)."""
    world = SimWorld(context, executor)
    world.load_world(ROOM)
    robot = world.add_robot(cmd_timeout=0.5)
    user = world.add_node(node_class)
    world.advance(seconds)
    return robot, user, world


def test_a_user_node_stops_by_its_scan_and_repeats_bit_for_bit(ros_context, request):
    executor = request.config.getoption('--mrk-executor')
    robot, user, world = run(ros_context, executor, Bumper)
    x = robot.pose[0]
    assert 4.9 - 0.5 - 0.05 <= x <= 4.9 - 0.45 + 1e-9  # stopped within a tick (0.05 m) of 0.5 m
    assert robot.contact is None and user.scans >= 100
    k = np.argmin(np.abs(robot.scan_angles))
    assert robot.scan[k] == pytest.approx((4.9 - x) / np.cos(robot.scan_angles[k]), abs=1e-5)
    assert robot.scan_time == pytest.approx(world.time, abs=0.11)
    first = (robot.history.eta.tobytes(), robot.scan.tobytes())
    world.close()
    robot, user, world = run(ros_context, executor, Bumper)
    assert (robot.history.eta.tobytes(), robot.scan.tobytes()) == first
    world.close()


def test_a_robot_that_rams_a_wall_stops_at_it(ros_context, request):
    world = SimWorld(ros_context, request.config.getoption('--mrk-executor'))
    world.load_world(ROOM)
    robot = world.add_robot(cmd_timeout=0.5)
    world.add_node(Rammer)
    odometry = world.record('odom', Odometry)
    world.advance(8.0)
    radius = robot.node.world.base.config.footprint_radius()
    assert robot.contact == 'map'
    assert 4.9 - radius - 1e-3 <= robot.pose[0] <= 4.9 - radius + 1e-9
    assert odometry[-1].twist.twist.linear.x == 0.0  # held at the wall: no motion reported
    assert odometry[-1].pose.pose.position.x == pytest.approx(robot.pose[0])
    world.close()


def test_load_world_refuses_a_bad_map_and_a_late_call(ros_context, tmp_path):
    world = SimWorld(ros_context)
    with pytest.raises(ValueError) as refused:
        world.load_world(str(tmp_path / 'none.yaml'))
    assert 'load_world' in str(refused.value) and 'none.yaml' in str(refused.value)
    world.add_robot()
    with pytest.raises(ValueError) as refused:
        world.load_world(ROOM)
    assert 'before add_robot' in str(refused.value)
    world.close()
