"""
The launch file, checked without launch (not on PyPI): its arguments, nodes and files.

The acceptance runs it under a real ``ros2 launch``; here: it compiles, declares every argument
with a default and a description, and what it starts (``launch_plan.plan``) names installed
executables and installed files, with the frames a namespace calls for.
"""

import ast
import os
from xml.etree import ElementTree

from helpers import INSTALL, installed, REPO
from mobile_robot_kinematics.core.robot_description import urdf
from mobile_robot_kinematics.ros import launch_plan
import pytest
import yaml


SHARE = os.path.join(INSTALL, 'share', 'mobile_robot_kinematics')
LAUNCH = os.path.join(REPO, 'launch', 'simulation.launch.py')
ISSUE_DEFAULTS = {'drive': 'body', 'controller': 'true', 'trajectory': 'figure8',
                  'rviz': 'false', 'robot_state_publisher': 'true', 'use_sim_time': 'false',
                  'namespace': ''}


def values(**changes):
    """Return launch argument values: the defaults with ``changes``."""
    base = {name: default for name, default, _ in launch_plan.ARGUMENTS}
    base['params_file'] = ''
    base.update(changes)
    return base


def by_executable(nodes):
    """Return {executable: node entry}."""
    return {node['executable']: node for node in nodes}


def test_launch_file_compiles_and_declares_every_argument():
    """It parses, imports only launch, launch_ros and this package, declares each argument."""
    with open(LAUNCH) as stream:
        tree = ast.parse(stream.read(), LAUNCH)
    compile(tree, LAUNCH, 'exec')
    roots = {(node.module or '').split('.')[0] for node in ast.walk(tree)
             if isinstance(node, ast.ImportFrom)}
    assert roots == {'launch', 'launch_ros', 'mobile_robot_kinematics'}
    calls = [node for node in ast.walk(tree) if isinstance(node, ast.Call)
             and getattr(node.func, 'id', '') == 'DeclareLaunchArgument']
    assert calls and {kw.arg for kw in calls[0].keywords} >= {'default_value', 'description'}
    names = [name for name, _, _ in launch_plan.ARGUMENTS]
    assert names[:len(ISSUE_DEFAULTS)] == list(ISSUE_DEFAULTS)
    assert set(names) == set(ISSUE_DEFAULTS) | {'params_file', 'publish_clock'}
    for name, default, description in launch_plan.ARGUMENTS:
        assert description.endswith('.') and len(description) > 20, name
        assert name == 'params_file' or default == ISSUE_DEFAULTS.get(name, 'false')


def test_launch_rviz_config_and_parameters_are_installed():
    """setup.py installs the launch file, the RViz file and config/simulation.yaml."""
    for path in ('launch/simulation.launch.py', 'rviz/simulation.rviz',
                 'config/simulation.yaml'):
        with open(os.path.join(SHARE, path)) as installed_file, \
                open(os.path.join(REPO, path)) as source:
            assert installed_file.read() == source.read(), path


def test_default_plan_starts_the_installed_nodes_with_installed_files():
    """Simulator, controller and robot_state_publisher; every file it names exists."""
    nodes = by_executable(launch_plan.plan(values(), SHARE))
    assert list(nodes) == ['simulator', 'controller', 'robot_state_publisher']
    for executable in ('simulator', 'controller'):
        assert nodes[executable]['package'] == 'mobile_robot_kinematics'
        installed(executable)
        params_file, overrides = nodes[executable]['parameters']
        assert params_file == os.path.join(SHARE, 'config', 'simulation.yaml')
        assert os.path.exists(params_file)
        assert overrides['use_sim_time'] is False and overrides['odom_frame_id'] == 'odom'
    manifest = ElementTree.parse(os.path.join(REPO, 'package.xml')).getroot()
    exec_depends = {element.text for element in manifest.iter('exec_depend')}
    assert {'launch', 'launch_ros', 'robot_state_publisher', 'rviz2', 'tf2_ros'} <= exec_depends
    description = nodes['robot_state_publisher']['parameters'][0]['robot_description']
    assert description == urdf('body')


def test_namespace_prefixes_frames_and_rviz_and_drive_reaches_every_node():
    """namespace:=r1 drive:=mecanum rviz:=true: frames r1/..., the mecanum model, rviz -f."""
    nodes = by_executable(launch_plan.plan(values(namespace='/r1', drive='mecanum',
                                                  rviz='true'), SHARE))
    assert all(node['namespace'] == 'r1' for node in nodes.values())
    for executable in ('simulator', 'controller'):
        overrides = nodes[executable]['parameters'][1]
        assert (overrides['odom_frame_id'], overrides['base_frame_id'], overrides['drive']) == \
            ('r1/odom', 'r1/base_link', 'mecanum')
    rsp = nodes['robot_state_publisher']['parameters'][0]
    assert rsp['frame_prefix'] == 'r1/'
    joints = [j.get('name') for j in ElementTree.fromstring(rsp['robot_description'])
              .iter('joint')]
    assert joints == ['front_left_wheel_joint', 'front_right_wheel_joint',
                      'rear_left_wheel_joint', 'rear_right_wheel_joint', 'base_scan_joint']
    arguments = nodes['rviz2']['arguments']
    assert arguments == ['-d', os.path.join(SHARE, 'rviz', 'simulation.rviz'), '-f', 'r1/odom']
    assert os.path.exists(arguments[1])


def test_switches_and_the_clock():
    """Without controller or robot_state_publisher; with publish_clock use_sim_time for all."""
    nodes = by_executable(launch_plan.plan(values(controller='false',
                                                  robot_state_publisher='false'), SHARE))
    assert list(nodes) == ['simulator']
    nodes = by_executable(launch_plan.plan(values(publish_clock='true', rviz='true'), SHARE))
    assert nodes['simulator']['parameters'][1]['publish_clock'] is True
    assert nodes['controller']['parameters'][1]['trigger'] == 'odometry'
    for node in nodes.values():
        assert node['parameters'][-1]['use_sim_time'] is True, node['executable']


def test_geometry_comes_from_the_parameter_file(tmp_path):
    """The robot description uses the simulator's geometry in params_file."""
    params = tmp_path / 'mine.yaml'
    params.write_text(yaml.safe_dump({'/**/simulator': {'ros__parameters': {
        'wheel_radius': 0.1, 'track_width': 0.5}}}))
    nodes = by_executable(launch_plan.plan(values(params_file=str(params),
                                                  drive='differential'), SHARE))
    description = nodes['robot_state_publisher']['parameters'][0]['robot_description']
    assert description == urdf('differential', wheel_radius=0.1, track_width=0.5)


@pytest.mark.parametrize('changes, message', [
    ({'drive': 'tank'}, "launch argument 'drive' must be one of"),
    ({'rviz': 'yes'}, "launch argument 'rviz' must be true or false"),
])
def test_bad_argument_is_named(changes, message):
    """A bad launch argument stops the plan with its name."""
    with pytest.raises(launch_plan.LaunchError, match=message):
        launch_plan.plan(values(**changes), SHARE)
