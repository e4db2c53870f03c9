"""The drop-in for nav2_loopback_sim: its launch arguments, its parameters, its topics."""

import ast
import math
import os

from helpers import INSTALL, occupancy_grid, spin_until
from mobile_robot_kinematics.core.kinematics import map_to_odom
from mobile_robot_kinematics.ros import loopback_plan
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import OccupancyGrid, Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan


SHARE = os.path.join(INSTALL, 'share', 'mobile_robot_kinematics')
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_the_launch_file_declares_the_loopbacks_arguments():
    path = os.path.join(SHARE, 'launch', 'nav2_loopback.launch.py')
    ast.parse(open(path).read())
    assert [name for name, _, _ in loopback_plan.ARGUMENTS] == ['params_file', 'scan_frame_id']


def test_nav2s_section_becomes_our_parameters(tmp_path):
    (tmp_path / 'nav2_params.yaml').write_text(
        'amcl:\n  ros__parameters:\n    alpha1: 0.2\n'
        'loopback_simulator:\n  ros__parameters:\n    base_frame_id: "base_footprint"\n'
        '    update_duration: 0.02\n    enable_stamped_cmd_vel: true\n'
        '    scan_angle_increment: 0.02617\n    publish_clock: true\n    mystery: 1\n')
    params = loopback_plan.loopback_parameters(str(tmp_path / 'nav2_params.yaml'))
    ours, unused = loopback_plan.translate(params)
    assert ours == {'base_frame_id': 'base_footprint', 'dt': 0.02, 'cmd_vel_stamped': True,
                    'scan_angle_increment': 0.02617, 'publish_clock': True}
    assert unused == ['mystery']
    (node,) = loopback_plan.plan({'params_file': str(tmp_path / 'nav2_params.yaml'),
                                  'scan_frame_id': 'rplidar_link'}, SHARE)
    assert node['name'] == 'loopback_simulator' and node['executable'] == 'simulator'
    assert node['parameters'][0]['scan_frame_id'] == 'rplidar_link'
    assert node['parameters'][0]['map_topic'] == '/map'
    assert os.path.isfile(os.path.join(INSTALL, 'lib', 'mobile_robot_kinematics', 'simulator'))


def test_the_drop_in_takes_map_servers_map_and_scans_on_its_clock(context, executor, probe):
    (entry,) = loopback_plan.plan({'params_file': '', 'scan_frame_id': 'base_scan'}, SHARE)
    node = SimulatorNode(context=context, cli_args=['--ros-args', '-r',
                                                    f'__node:={entry["name"]}'],
                         parameter_overrides=[Parameter(k, value=v) for k, v in
                                              entry['parameters'][0].items()])
    executor.add_node(node)
    assert node.get_name() == 'loopback_simulator' and node.config.dt == 0.02
    served = probe.create_publisher(OccupancyGrid, '/map', LATCHED)  # as map_server serves it
    cells = np.zeros((100, 200), np.int8)
    cells[:, 150] = 100  # a wall at x = 2.5
    served.publish(occupancy_grid(cells, 0.05, (-5.0, -2.5)))
    scans, odom, clock = [], [], []
    probe.create_subscription(LaserScan, 'scan', scans.append, qos_profile_sensor_data)
    probe.create_subscription(Odometry, 'odom', odom.append, 10)
    probe.create_subscription(Clock, '/clock', clock.append, 10)
    assert spin_until(executor, lambda: node.world.grid is not None and len(scans) >= 3,
                      timeout=20.0)
    scan = scans[-1]
    assert scan.header.frame_id == 'base_scan' and odom and clock
    assert odom[-1].child_frame_id == 'base_footprint'
    angles = scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
    ahead = int(np.argmin(np.abs(angles)))
    assert scan.ranges[ahead] == pytest.approx(2.5 / math.cos(angles[ahead]), abs=1e-5)
    stamp = scan.header.stamp.sec * 10 ** 9 + scan.header.stamp.nanosec
    assert stamp % (20 * 10 ** 6) == 0  # cast at a tick of its own clock (dt 0.02 s)


def test_map_to_odom_puts_drifted_odometry_on_the_truth():
    truth = np.array([[2.0, 1.0, 0.7], [0.0, 0.0, 0.0]])
    odom = np.array([[1.8, 1.3, 0.5], [0.0, 0.0, 0.0]])
    t = map_to_odom(truth, odom)
    for (x, y, a), (ox, oy, oa), (tx, ty, ta) in zip(t, odom, truth):
        c, s = math.cos(a), math.sin(a)
        assert (x + c * ox - s * oy, y + s * ox + c * oy) == pytest.approx((tx, ty))
        assert math.remainder(a + oa - ta, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert t[1].tolist() == [0.0, 0.0, 0.0]
