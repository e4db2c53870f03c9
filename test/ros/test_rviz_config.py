"""rviz/simulation.rviz: valid YAML, fixed frame odom, and only topics that the nodes offer."""

import os

from helpers import REPO, spin_until
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
import yaml


# Published by robot_state_publisher (C++, not installable here) from the launch file.
ROBOT_STATE_PUBLISHER = {'/robot_description'}


def config():
    """Return the parsed RViz configuration."""
    with open(os.path.join(REPO, 'rviz', 'simulation.rviz')) as stream:
        return yaml.safe_load(stream)


def topics(manager):
    """Return {display class: [topic]} of every display and tool that names a topic."""
    found = {}
    for item in manager['Displays'] + manager['Tools']:
        for key in ('Topic', 'Description Topic'):
            if key in item:
                found.setdefault(item['Class'], []).append('/' + item[key]['Value'])
    return found


def test_rviz_file_is_yaml_with_the_displays_and_frame():
    """Fixed frame odom; Grid, RobotModel, TF, Odometry, Path and the reference."""
    manager = config()['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'odom'
    classes = [display['Class'] for display in manager['Displays']]
    assert classes == ['rviz_default_plugins/Grid', 'rviz_default_plugins/RobotModel',
                       'rviz_default_plugins/TF', 'rviz_default_plugins/Odometry',
                       'rviz_default_plugins/Map', 'rviz_default_plugins/LaserScan',
                       'rviz_default_plugins/Path', 'rviz_default_plugins/Odometry']
    odometry = manager['Displays'][3]
    assert odometry['Topic']['Value'] == 'odom' and odometry['Keep'] > 1
    path = manager['Displays'][6]
    assert path['Topic']['Durability Policy'] == 'Transient Local'  # ~/desired_path is latched
    assert manager['Displays'][4]['Topic']['Durability Policy'] == 'Transient Local'  # /map
    assert manager['Displays'][5]['Topic']['Reliability Policy'] == 'Best Effort'  # sensor QoS


def test_every_topic_is_offered_by_the_nodes(make_node, probe, executor):
    """Each topic the file names is published (or, for tools, subscribed) by a node."""
    make_node(SimulatorNode, drive='mecanum',
              world='package://mobile_robot_kinematics/worlds/room.yaml')
    make_node(ControllerNode)
    named = topics(config()['Visualization Manager'])
    wanted = {topic for display, names in named.items() for topic in names
              if display != 'rviz_default_plugins/SetInitialPose'}
    assert spin_until(executor, lambda: wanted - ROBOT_STATE_PUBLISHER <= {
        name for name, _ in probe.get_topic_names_and_types()
        if probe.count_publishers(name)})
    for tool_topic in named['rviz_default_plugins/SetInitialPose']:
        assert spin_until(executor, lambda: probe.count_subscribers(tool_topic) > 0)
    assert wanted == {'/robot_description', '/odom', '/controller/desired_path',
                      '/controller/reference', '/map', '/scan'}
