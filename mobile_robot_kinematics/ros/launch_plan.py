"""
What ``launch/simulation.launch.py`` starts, as plain data: its arguments and its nodes.

The launch file declares ``ARGUMENTS`` and turns each entry of ``plan(values, share)`` into a
``launch_ros.actions.Node``; keeping the decisions here lets them be tested without launch.
A namespace prefixes the frames (``<ns>/odom``, ``<ns>/base_link``, robot_state_publisher's
``frame_prefix``) as well as the topics; the robot description is built from the simulator's
geometry in the parameter file, so the model in RViz has its wheels where W has them.
"""

import os

from mobile_robot_kinematics.core import robot_description
from mobile_robot_kinematics.core.trajectories import SHAPES
from mobile_robot_kinematics.core.wheels import DRIVE_NAMES
import yaml

PACKAGE = 'mobile_robot_kinematics'
GEOMETRY = ('wheel_radius', 'track_width', 'half_length', 'half_width', 'base_radius',
            'omni_angles', 'wheel_joint_prefix')

# (name, default, description); params_file's default is the installed config/simulation.yaml.
ARGUMENTS = (
    ('drive', 'body', 'Drive of the robot: ' + ', '.join(DRIVE_NAMES) + '.'),
    ('controller', 'true', 'Start the controller, which tracks the trajectory.'),
    ('trajectory', 'figure8', 'Trajectory of the controller: ' + ', '.join(SHAPES) + '.'),
    ('rviz', 'false', 'Start rviz2 with the shipped configuration (rviz/simulation.rviz).'),
    ('robot_state_publisher', 'true',
     'Start robot_state_publisher with the robot description of the drive.'),
    ('use_sim_time', 'false', 'Run every node on the /clock topic (simulated time).'),
    ('namespace', '', 'Namespace of every node; the frames become <namespace>/odom and '
     '<namespace>/base_link.'),
    ('params_file', None, 'Parameter file for the nodes (sections /**/simulator and '
     '/**/controller); default: the installed config/simulation.yaml.'),
    ('publish_clock', 'false', 'The simulator owns the clock: it publishes /clock and every '
     'node runs with use_sim_time (see speed_factor and lockstep in the parameter file).'),
)


class LaunchError(ValueError):
    """A launch argument with a value the plan cannot use: the message names it."""


def flag(values, name):
    """Return a true / false launch argument as a bool; LaunchError names any other value."""
    text = str(values[name]).strip().lower()
    if text not in ('true', 'false'):
        raise LaunchError(f"launch argument '{name}' must be true or false (got {text!r})")
    return text == 'true'


def simulator_parameters(params_file):
    """Return the simulator's ros__parameters in a parameter file ({} when it has none)."""
    return section_parameters(params_file, 'simulator')


def section_parameters(params_file, node_name):
    """Return the ros__parameters of node_name (and of /**) in a parameter file."""
    with open(params_file) as stream:
        try:
            document = yaml.safe_load(stream) or {}
        except yaml.YAMLError as error:
            raise ValueError(f'{params_file}: not YAML: {str(error).splitlines()[0]}') from None
    if not isinstance(document, dict):
        raise ValueError(f'{params_file}: not a ROS parameter file (no node sections)')
    found = {}
    for key in ('/**', '/**/' + node_name, node_name, '/' + node_name):
        found.update((document.get(key) or {}).get('ros__parameters', {}))
    return found


def plan(values, share):
    """Return the nodes to start, as keyword arguments of launch_ros.actions.Node."""
    drive, namespace = values['drive'], values['namespace'].strip('/')
    if drive not in DRIVE_NAMES:
        raise LaunchError(f"launch argument 'drive' must be one of {', '.join(DRIVE_NAMES)} "
                          f'(got {drive!r})')
    params_file = values['params_file'] or os.path.join(share, 'config', 'simulation.yaml')
    prefix = f'{namespace}/' if namespace else ''
    clock = flag(values, 'publish_clock')
    common = {'use_sim_time': clock or flag(values, 'use_sim_time'), 'drive': drive,
              'odom_frame_id': f'{prefix}odom', 'base_frame_id': f'{prefix}base_link'}
    scan = simulator_parameters(params_file).get('scan_frame_id', 'base_scan')
    nodes = [_node('simulator', namespace, [params_file, dict(
        common, publish_clock=clock, scan_frame_id=f'{prefix}{scan}')])]
    if flag(values, 'controller'):
        nodes.append(_node('controller', namespace, [params_file, dict(
            common, trajectory=values['trajectory'],
            trigger='odometry' if clock else 'timer')]))
    if flag(values, 'robot_state_publisher'):
        geometry = {key: value for key, value in simulator_parameters(params_file).items()
                    if key in GEOMETRY}
        description = robot_description.urdf(drive, **geometry, scan_frame_id=scan)
        nodes.append({'package': 'robot_state_publisher', 'executable': 'robot_state_publisher',
                      'name': 'robot_state_publisher', 'namespace': namespace,
                      'output': 'screen', 'parameters': [{
                          'robot_description': description, 'frame_prefix': prefix,
                          'use_sim_time': common['use_sim_time']}]})
    if flag(values, 'rviz'):
        nodes.append({'package': 'rviz2', 'executable': 'rviz2', 'name': 'rviz2',
                      'namespace': namespace, 'output': 'screen',
                      'arguments': ['-d', os.path.join(share, 'rviz', 'simulation.rviz'),
                                    '-f', f'{prefix}odom'],
                      'parameters': [{'use_sim_time': common['use_sim_time']}]})
    return nodes


def _node(executable, namespace, parameters):
    return {'package': PACKAGE, 'executable': executable, 'name': executable,
            'namespace': namespace, 'output': 'screen', 'parameters': parameters}
