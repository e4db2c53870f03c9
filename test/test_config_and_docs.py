"""The parameter files in config/, the declared defaults and the README tables agree."""

import os
import re

from conftest import INSTALL, REPO
from mobile_robot_kinematics import controller_node, simulator_node
from mobile_robot_kinematics.controller_node import ControllerNode
from mobile_robot_kinematics.simulator_node import SimulatorNode
import pytest
import yaml

NODES = {'simulator': (simulator_node.SPECS, SimulatorNode),
         'controller': (controller_node.SPECS, ControllerNode)}


def readme_table(node):
    """Return {name: default text} of the README's parameter table for ``node``."""
    with open(os.path.join(REPO, 'README.md')) as stream:
        text = stream.read()
    section = text.split(f'## The {node} node', 1)[1].split('\n## ', 1)[0]
    return dict(re.findall(r'^\| `(\w+)` \| `([^`]*)` \|', section, flags=re.M))


@pytest.mark.parametrize('node', NODES)
def test_yaml_matches_declared_defaults(node):
    """config/NODE.yaml holds exactly the declared parameters with their defaults."""
    specs, _ = NODES[node]
    with open(os.path.join(REPO, 'config', f'{node}.yaml')) as stream:
        params = yaml.safe_load(stream)['/**']['ros__parameters']
    assert params == {spec.name: spec.default for spec in specs}


@pytest.mark.parametrize('node', NODES)
def test_readme_table_matches_declared_defaults(node):
    """The README lists every parameter of the node, with its default."""
    specs, _ = NODES[node]
    table = readme_table(node)
    assert list(table) == [spec.name for spec in specs]
    for spec in specs:
        assert yaml.safe_load(table[spec.name]) == spec.default, spec.name


@pytest.mark.parametrize('node', NODES)
def test_installed_yaml_loads_through_rcl(node):
    """The installed parameter file, given with --params-file, is parsed by rcl and accepted."""
    import rclpy
    from rclpy.context import Context
    specs, node_class = NODES[node]
    path = os.path.join(INSTALL, 'share', 'mobile_robot_kinematics', 'config', f'{node}.yaml')
    assert os.path.exists(path)
    context = Context()
    rclpy.init(context=context, args=['x', '--ros-args', '--params-file', path],
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    try:
        instance = node_class(context=context)
        for spec in specs:
            assert instance.get_parameter(spec.name).value == spec.default
        instance.destroy_node()
    finally:
        context.try_shutdown()


def test_every_time_parameter_says_its_unit():
    """Each time parameter's descriptor names seconds."""
    for node, (specs, _) in NODES.items():
        for spec in specs:
            if spec.name in ('dt', 'cmd_timeout', 'max_catchup', 'period', 'odom_timeout'):
                assert 'seconds (s)' in spec.description, (node, spec.name)
            if spec.name.endswith('frame_id'):
                assert isinstance(spec.default, str)
