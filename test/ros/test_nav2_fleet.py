"""Named robots in nav2_bringup's multi-robot layout: plain frames, each robot its own TF topic."""

import math

from geometry_msgs.msg import PoseWithCovarianceStamped
from mobile_robot_kinematics.core.parameters import simulator_defaults, SimulatorConfig
from mobile_robot_kinematics.ros import conversions
from nav_msgs.msg import Odometry
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan

ROOM = 'package://mobile_robot_kinematics/worlds/room.yaml'
NAMES = ['robot1', 'robot2', 'robot3']
POSES = [1.0, -1.0, 0.0, 2.0, -1.0, math.pi, 1.0, -2.0, 0.0]


def test_robot_names_set_the_count_and_are_checked():
    config = simulator_defaults(robot_names=('robot1', 'robot2'))
    assert config.robot_count == 2 and config.entity_names() == ['robot1', 'robot2']
    assert config.fleet and config.check() is None
    assert 'robot_count' in simulator_defaults(robot_names=('a', 'b'), robot_count=3).check()
    assert simulator_defaults(robot_names=('a', 'b'), robot_count=2).check() is None
    assert isinstance(config, SimulatorConfig)


def fleet(sim, layout):
    sim.load_world(ROOM)
    robots = sim.add_robot(robot_names=NAMES, initial_poses=POSES, tf_layout=layout,
                           robot_radius=0.2)
    return robots, {name: sim.record(f'/{name}/odom', Odometry) for name in NAMES}


@pytest.mark.parametrize('layout, odom, base, scan', [
    ('namespaced', 'odom', 'base_link', 'base_scan'),
    ('prefixed', 'robot2/odom', 'robot2/base_link', 'robot2/base_scan')])
def test_each_named_robot_has_its_topics_and_the_layouts_frames(sim, layout, odom, base, scan):
    robots, odometry = fleet(sim, layout)
    scans = sim.record('/robot2/scan', LaserScan, qos_profile_sensor_data)
    assert [r.name for r in robots] == NAMES
    sim.advance(0.5)
    last = odometry['robot2'][-1]
    assert (last.header.frame_id, last.child_frame_id) == (odom, base)
    assert last.pose.pose.position.x == pytest.approx(2.0)
    assert scans and scans[-1].header.frame_id == scan
    node = robots[0].node
    assert {e.frames for e in node.entities.values()} == (
        {('odom', 'base_link')} if layout == 'namespaced' else
        {(f'{n}/odom', f'{n}/base_link') for n in NAMES})
    # robot2 at (2, -1) facing -x sees robot1 at (1, -1): 1 m less robot1's radius
    ranges = robots[1].scan
    ahead = min(range(len(ranges)), key=lambda k: abs(robots[1].scan_angles[k]))
    a = float(robots[1].scan_angles[ahead])
    assert ranges[ahead] == pytest.approx(math.cos(a) - math.sqrt(0.04 - math.sin(a) ** 2),
                                          abs=1e-5)


def test_initialpose_in_map_moves_only_that_robot(sim):
    robots, _ = fleet(sim, 'namespaced')
    sim.advance(0.2)
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = 'map'
    msg.pose.pose.position.x, msg.pose.pose.position.y = 3.0, -2.5
    msg.pose.pose.orientation.w = 1.0
    sim.publish('/robot3/initialpose', msg)
    sim.advance(0.1)
    assert robots[2].pose == pytest.approx((3.0, -2.5, 0.0))
    assert robots[0].pose == pytest.approx((1.0, -1.0, 0.0))
    assert robots[1].pose == pytest.approx((2.0, -1.0, math.pi))


def test_the_namespaced_tf_topics_and_transforms(sim):
    robots, _ = fleet(sim, 'namespaced')
    sim.advance(0.1)
    node = robots[0].node
    group = node.world.base
    io, plant = node.group_io(group), group.plant
    stamp = conversions.ns_to_stamp(0)
    trees = io.transforms(group.entities, plant.odom_eta.tolist(), plant.odom_eta, stamp)
    pairs = [[(t.header.frame_id, t.child_frame_id) for t in tree] for tree in trees]
    assert pairs == [[('odom', 'base_link'), ('map', 'odom')]] * 3  # each robot's own tree
    x = [tree[0].transform.translation.x for tree in trees]
    assert x == pytest.approx([1.0, 2.0, 1.0])


def test_the_controllers_summary_has_a_line_per_robot(sim, capfd):
    from mobile_robot_kinematics.core.tracker import State
    from mobile_robot_kinematics.ros.controller_io import robot_lines
    from mobile_robot_kinematics.ros.controller_node import ControllerNode
    sim.add_robot(robot_names=NAMES, initial_poses=POSES, dt=0.02, integration_method='exact')
    controller = sim.add_node(ControllerNode, robot_names=NAMES, initial_poses=POSES, dt=0.02,
                              trajectory='line', size=0.5, period=2.0, loop=False,
                              summary_robots=2)
    sim.run_until(lambda: controller.tracker.state is State.FINISHED, timeout=10.0)
    summary = controller.tracker.summaries[-1]
    assert summary['robots'] == 3 and len(summary['per_robot']) == 3  # every robot in the data
    lines = robot_lines(summary, NAMES, 2)
    assert [line.split(':')[0].strip() for line in lines[:2]] == ['robot1', 'robot2']
    # robot2 starts facing -x: the line's final heading is pi off, so its goal times out
    assert lines[0].endswith('; goal reached') and lines[1].endswith('; goal timed out')
    assert [r['goal'] for r in summary['per_robot']] == ['reached', 'timed out', 'reached']
    assert lines[2] == '  ... and 1 more robots (summary_robots 2; all in the summary data)'
    rms = summary['per_robot'][1]['rms']
    assert f'RMS {1e3 * rms:.3f} mm' in lines[1]
    logged = capfd.readouterr().err
    logged = logged.splitlines()
    fleet_line = next(k for k, line in enumerate(logged) if 'within goal_tolerance' in line)
    after = [line.split(']: ', 1)[-1] for line in logged[fleet_line + 1:fleet_line + 4]]
    assert after == lines
    assert robot_lines(summary, NAMES, 0) == []
    lost = dict(summary, lost=[2])
    assert robot_lines(lost, NAMES, 3)[2].endswith('; goal lost')
