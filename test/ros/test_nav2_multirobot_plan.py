"""The Nav2 fleet launch: its robots argument, its plan as data, and the simulator it starts."""

import ast
import math
import os

from helpers import INSTALL
from mobile_robot_kinematics.core.robot_poses import parse_robots, RobotsError
from mobile_robot_kinematics.ros import multirobot_plan
from mobile_robot_kinematics.ros.launch_plan import LaunchError
from nav_msgs.msg import Odometry
import pytest

SHARE = os.path.join(INSTALL, 'share', 'mobile_robot_kinematics')
DEFAULTS = {'robots': multirobot_plan.DEFAULT_ROBOTS, 'map': '', 'params_file': '',
            'use_sim_time': 'true', 'use_robot_state_pub': 'true'}


def test_the_robots_syntax_of_nav2_bringup():
    text = ('robot1={x: 1.0, y: 1.0, yaw: 1.5707}; '
            'robot2={x: 1.0, y: 2.5, z: 1.0, roll: 0.0, pitch: 1.5707, yaw: -3}; '
            'robot3={y: -1e-1};')
    assert parse_robots(text) == [('robot1', (1.0, 1.0, 1.5707)), ('robot2', (1.0, 2.5, -3.0)),
                                  ('robot3', (0.0, -0.1, 0.0))]


@pytest.mark.parametrize('text, fault', [
    ('', 'no robots'),
    ('robot1', "robot 1 ('robot1'): expected name="),
    ('robot1={x: 1.0}; robot1={x: 2.0}', "robot 2 ('robot1'): the name is given twice"),
    ('2robot={x: 1.0}', 'the name must start with a letter'),
    ('robot1={x: one}', "x must be a finite number (got 'one')"),
    ('robot1={x: .inf}', 'x must be a finite number'),
    ('robot1={speed: 1.0}', "'speed: 1.0' is not one of x, y, z, roll, pitch, yaw"),
    ('robot1=[1, 2]', 'the pose must be a mapping in braces'),
    ('robot1={x: 1, x: 2}', 'x is given twice')])
def test_a_bad_robots_string_is_one_line_and_nothing_starts(text, fault):
    with pytest.raises(RobotsError, match=None) as caught:
        parse_robots(text)
    assert fault in str(caught.value) and '\n' not in str(caught.value)
    with pytest.raises(LaunchError) as caught:
        multirobot_plan.plan(dict(DEFAULTS, robots=text), SHARE)
    assert str(caught.value).startswith("launch argument 'robots': ") and fault in str(
        caught.value)


def test_the_installed_launch_file_declares_the_plans_arguments():
    path = os.path.join(SHARE, 'launch', 'nav2_multirobot_loopback.launch.py')
    tree = ast.parse(open(path).read())
    imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                and node.module == 'mobile_robot_kinematics.ros.multirobot_plan'
                for alias in node.names}
    assert {'ARGUMENTS', 'plan'} <= imported
    assert [name for name, _, _ in multirobot_plan.ARGUMENTS] == [
        'robots', 'map', 'params_file', 'use_sim_time', 'use_robot_state_pub']


def test_the_default_plan_one_simulator_and_a_state_publisher_per_robot():
    simulator, *publishers = multirobot_plan.plan(DEFAULTS, SHARE)
    assert simulator['executable'] == 'simulator' and simulator['name'] == 'loopback_simulator'
    ours = simulator['parameters'][0]
    assert ours['robot_names'] == ['robot1', 'robot2'] and ours['tf_layout'] == 'namespaced'
    assert ours['initial_poses'] == [0.0, 0.0, 0.0, 0.0, 2.0, 0.0]
    assert ours['world'] == os.path.join(SHARE, 'worlds', 'warehouse.yaml')
    assert ours['dt'] == 0.02 and ours['publish_clock'] and ours['map_topic'] == ''
    assert os.path.isfile(ours['world'])
    assert [p['namespace'] for p in publishers] == ['robot1', 'robot2']
    for node in publishers:
        assert node['executable'] == 'robot_state_publisher'
        assert node['remappings'] == [('/tf', 'tf'), ('/tf_static', 'tf_static')]
        urdf = node['parameters'][0]['robot_description']
        assert '<link name="base_footprint"' in urdf and '<link name="base_scan"' in urdf


def test_nav2s_placeholders_and_yaw_in_the_plan(tmp_path):
    params = tmp_path / 'nav2_multirobot_params.yaml'
    params.write_text('loopback_simulator:\n  ros__parameters:\n'
                      '    base_frame_id: "base_link"\n    update_duration: 0.05\n'
                      '    scan_frame_id: "<robot_namespace>/laser"\n'
                      '    odom_frame_id: "<robot_namespace>odom"\n')
    simulator, *publishers = multirobot_plan.plan(dict(
        DEFAULTS, params_file=str(params), robots='a={x: 1.0, y: 2.0, yaw: 1.5707}',
        use_sim_time='false'), SHARE)
    ours = simulator['parameters'][0]
    assert (ours['scan_frame_id'], ours['odom_frame_id'], ours['dt']) == ('laser', 'odom', 0.05)
    assert ours['initial_poses'] == [1.0, 2.0, 1.5707] and ours['use_sim_time'] is False
    assert len(publishers) == 1 and '<link name="laser"' in publishers[0]['parameters'][0][
        'robot_description']
    with pytest.raises(LaunchError, match="'use_sim_time' must be true or false"):
        multirobot_plan.plan(dict(DEFAULTS, use_sim_time='maybe'), SHARE)
    alone = multirobot_plan.plan(dict(DEFAULTS, use_robot_state_pub='false'), SHARE)
    assert [node['executable'] for node in alone] == ['simulator']


def test_the_plans_simulator_runs_the_fleet_in_its_namespaces(sim):
    ours = dict(multirobot_plan.plan(DEFAULTS, SHARE)[0]['parameters'][0])
    for name in ('use_sim_time', 'publish_clock'):  # the world gives the time here
        ours.pop(name)
    odometry = sim.record('/robot2/odom', Odometry)
    robots = sim.add_robot(**ours)
    sim.advance(0.1)
    assert [r.name for r in robots] == ['robot1', 'robot2']
    assert robots[1].pose == pytest.approx((0.0, 2.0, 0.0))
    last = odometry[-1]
    assert (last.header.frame_id, last.child_frame_id) == ('odom', 'base_footprint')
    node = robots[0].node
    assert node.world.grid is not None and node.world.grid.name.endswith('warehouse')
    assert not math.isnan(robots[0].scan[0]) and len(robots[0].scan) > 200
