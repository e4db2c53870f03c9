"""
What ``launch/nav2_multirobot_loopback.launch.py`` starts: one simulator for a Nav2 fleet.

nav2_bringup runs a fleet by giving each robot a namespace: its ``robots`` argument
(``ParseMultiRobotPose``'s syntax, read by ``core.robot_poses``) names them and their start
poses, and each robot's nodes remap /tf -> tf and /tf_static -> tf_static. This plan starts one
simulator (``loopback_simulator``, its own /clock) for every robot, named by ``robot_names``
with ``tf_layout`` namespaced: each robot's odom -> base and map -> odom on ``<name>/tf`` with
plain frame ids, its topics ``<name>/cmd_vel``, ``odom``, ``scan``, ``initialpose``. Beside it,
per robot, robot_state_publisher in the robot's namespace publishes the robot description's
static transforms (base -> scan) on ``<name>/tf_static``. The parameters come from the
``loopback_simulator`` section of ``params_file`` as ``nav2_loopback.launch.py`` reads them,
nav2_bringup's ``<robot_namespace>`` placeholders dropped (one simulator scopes every robot).
"""

import os

from mobile_robot_kinematics.core import robot_description
from mobile_robot_kinematics.core.robot_poses import parse_robots, RobotsError
from mobile_robot_kinematics.ros.launch_plan import flag, LaunchError, PACKAGE
from mobile_robot_kinematics.ros.loopback_plan import loopback_parameters, NODE_NAME, translate

DEFAULT_ROBOTS = 'robot1={x: 0.0, y: 0.0, yaw: 0.0}; robot2={x: 0.0, y: 2.0, yaw: 0.0}'
PLACEHOLDER = '<robot_namespace>'
REMAPPINGS = [('/tf', 'tf'), ('/tf_static', 'tf_static')]  # nav2_bringup's, per robot
DEFAULT_FILES = {'map': ('worlds', 'warehouse.yaml'),  # in the installed share, when not given
                 'params_file': ('config', 'nav2_loopback.yaml')}
ARGUMENTS = (  # (name, default, description); None: a file of the installed share
    ('robots', DEFAULT_ROBOTS, "The robots, as nav2_bringup's multi-robot launch takes them: "
     "'name={x: m, y: m, yaw: rad}; ...' (z, roll, pitch accepted and ignored)."),
    ('map', None, "Map YAML (map_server's format) the fleet drives in; default: the shipped "
     'worlds/warehouse.yaml.'),
    ('params_file', None, "Parameter file with a loopback_simulator section (nav2_bringup's "
     "`<robot_namespace>` placeholders accepted); default: this package's "
     'config/nav2_loopback.yaml.'),
    ('use_sim_time', 'true', "Run the nodes on the simulator's /clock."),
    ('use_robot_state_pub', 'true', "Start robot_state_publisher in each robot's namespace "
     "(nav2_bringup's name; false where the robots' descriptions are published otherwise)."),
)


def without_placeholders(value):
    """Return a parameter value with nav2_bringup's <robot_namespace> placeholder dropped."""
    if isinstance(value, str):
        return value.replace(PLACEHOLDER + '/', '').replace(PLACEHOLDER, '').lstrip('/') \
            if PLACEHOLDER in value else value
    if isinstance(value, list):
        return [without_placeholders(item) for item in value]
    return value


def plan(values, share):
    """Return the nodes to start, as keyword arguments of launch_ros.actions.Node."""
    try:
        robots = parse_robots(values['robots'])
    except RobotsError as error:
        raise LaunchError(f"launch argument 'robots': {error}") from None
    use_sim_time, state_publishers = flag(values, 'use_sim_time'), flag(
        values, 'use_robot_state_pub')
    params_file = values['params_file'] or os.path.join(share, *DEFAULT_FILES['params_file'])
    world = values['map'] or os.path.join(share, *DEFAULT_FILES['map'])
    section = {key: without_placeholders(value)
               for key, value in loopback_parameters(params_file).items()}
    ours, _ = translate(section)
    ours.setdefault('publish_clock', True)  # the loopback's default: it owns the clock
    ours.update(use_sim_time=use_sim_time, world=world, map_topic='', tf_layout='namespaced',
                robot_names=[name for name, _ in robots],
                initial_poses=[float(c) for _, pose in robots for c in pose])
    nodes = [{'package': PACKAGE, 'executable': 'simulator', 'name': NODE_NAME,
              'output': 'screen', 'parameters': [ours]}]
    description = robot_description.urdf(
        'body', base_frame_id=ours.get('base_frame_id', 'base_link'),
        scan_frame_id=ours.get('scan_frame_id', 'base_scan'))
    for name, _ in robots if state_publishers else ():
        nodes.append({'package': 'robot_state_publisher', 'executable': 'robot_state_publisher',
                      'name': 'robot_state_publisher', 'namespace': name, 'output': 'screen',
                      'remappings': REMAPPINGS, 'parameters': [{
                          'robot_description': description, 'use_sim_time': use_sim_time}]})
    return nodes
