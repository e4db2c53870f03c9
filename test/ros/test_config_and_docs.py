"""One declaration per parameter: the descriptors, configs, config/*.yaml and the site agree."""

import dataclasses
import math
import os

from helpers import INSTALL, REPO
from mobile_robot_kinematics.ros.controller_node import ControllerConfig, ControllerNode
from mobile_robot_kinematics.ros.simulator_node import SimulatorConfig, SimulatorNode
from mobile_robot_kinematics.tools import parameter_docs
import pytest
import yaml


NODES = {'simulator': (SimulatorNode, SimulatorConfig),
         'controller': (ControllerNode, ControllerConfig)}
STRUCTURAL = {'drive', 'cmd_vel_stamped', 'odom_frame_id', 'base_frame_id'}


def read(*path):
    """Return the text of a file in the repository."""
    with open(os.path.join(REPO, *path)) as stream:
        return stream.read()


@pytest.mark.parametrize('node', NODES)
def test_yaml_is_written_from_the_declarations(node):
    """config/NODE.yaml is what `make docs` writes, and loads back as the declared defaults."""
    assert read('config', f'{node}.yaml') == parameter_docs.yaml_text(node), 'run make docs'
    params = yaml.safe_load(read('config', f'{node}.yaml'))['/**']['ros__parameters']
    assert params == {spec.name: spec.default for spec in parameter_docs.NODES[node]}


def test_site_tables_are_written_from_the_declarations():
    """The site's parameter and launch-argument tables are what `make docs` writes."""
    texts = [read(page) for page in parameter_docs.PAGES]
    for text in texts:
        assert text == parameter_docs.with_tables(text), 'run make docs'
    for node in NODES:
        assert any(parameter_docs.BEGIN.format(node) in text for text in texts)
    for marker, _, _ in parameter_docs.LAUNCHES:  # each launch file's table is on a page
        assert any(f'<!-- {marker} -->' in text for text in texts)


@pytest.mark.parametrize('node', NODES)
def test_config_has_one_field_per_parameter(node):
    """The frozen config is made from the same rows, in the same order."""
    _, config = NODES[node]
    names = [field.name for field in dataclasses.fields(config)]
    assert names == [spec.name for spec in parameter_docs.NODES[node]]


@pytest.mark.parametrize('node', NODES)
def test_one_range_per_parameter(node, context):
    """The descriptor's range is the spec's; our own check refuses just outside it."""
    node_class, _ = NODES[node]
    instance = node_class(context=context)
    try:
        for spec in parameter_docs.NODES[node]:
            descriptor = instance.describe_parameter(spec.name)
            assert descriptor.read_only == spec.read_only, spec.name
            assert descriptor.description == spec.description
            if spec.low is None:
                assert not descriptor.floating_point_range, spec.name
                continue
            integer = isinstance(spec.default, int)
            (bounds,) = (descriptor.integer_range if integer
                         else descriptor.floating_point_range)
            assert (bounds.from_value, bounds.to_value) == (spec.low, spec.high), spec.name
            assert spec.reason(spec.low) is None and spec.reason(spec.high) is None
            below = spec.low - 1 if integer else math.nextafter(spec.low, -math.inf)
            above = spec.high + 1 if integer else math.nextafter(spec.high, math.inf)
            assert 'must be in' in spec.reason(below) and 'must be in' in spec.reason(above)
    finally:
        instance.destroy_node()


def test_structural_parameters_are_read_only():
    """drive, the message type, the frames and the joint prefix are fixed at start-up."""
    for node in NODES:
        read_only = {spec.name for spec in parameter_docs.NODES[node] if spec.read_only}
        assert STRUCTURAL <= read_only, node
    assert 'wheel_joint_prefix' in {s.name for s in parameter_docs.NODES['simulator']
                                    if s.read_only}


@pytest.mark.parametrize('node', NODES)
def test_installed_yaml_loads_through_rcl(node):
    """The installed parameter file, given with --params-file, is parsed by rcl and accepted."""
    import rclpy
    from rclpy.context import Context
    node_class, _ = NODES[node]
    path = os.path.join(INSTALL, 'share', 'mobile_robot_kinematics', 'config', f'{node}.yaml')
    assert os.path.exists(path)
    context = Context()
    rclpy.init(context=context, args=['x', '--ros-args', '--params-file', path],
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    try:
        instance = node_class(context=context)
        for spec in parameter_docs.NODES[node]:
            value = instance.get_parameter(spec.name).value
            if spec.dynamic and spec.default == []:
                assert value is None  # rcl reads [] as "not set", which the node takes as empty
                assert getattr(instance.config, spec.name) is None
            else:
                assert value == spec.default
        instance.destroy_node()
    finally:
        context.try_shutdown()


def test_every_time_parameter_says_its_unit():
    """Each time parameter's description names seconds; frame parameters are strings."""
    for node, specs in parameter_docs.NODES.items():
        for spec in specs:
            if spec.name in ('dt', 'cmd_timeout', 'max_catchup', 'period', 'odom_timeout',
                             'start_delay'):
                assert 'seconds (s)' in spec.description, (node, spec.name)
            if spec.name.endswith('frame_id'):
                assert isinstance(spec.default, str)
