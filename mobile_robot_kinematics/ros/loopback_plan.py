"""
What ``launch/nav2_loopback.launch.py`` starts: this simulator in nav2_loopback_sim's place.

nav2_bringup includes ``nav2_loopback_sim``'s ``loopback_simulation.launch.py`` with two
arguments, ``params_file`` (its ``loopback_simulator`` section) and ``scan_frame_id``; this plan
takes the same two and starts the simulator under the same node name, with the section's
parameters by our names (``update_duration`` is dt, ``enable_stamped_cmd_vel`` is
cmd_vel_stamped; the frame and scan parameters share their names), its own /clock, and the map
that nav2's map_server serves on /map.
"""

import os

from mobile_robot_kinematics.core.parameters import SIMULATOR_SPECS
from mobile_robot_kinematics.ros.launch_plan import section_parameters

PACKAGE = 'mobile_robot_kinematics'
NODE_NAME = 'loopback_simulator'
ARGUMENTS = (
    ('params_file', None, 'Parameter file with a loopback_simulator section, as nav2_bringup '
     "passes its nav2_params.yaml; default: this package's config/nav2_loopback.yaml."),
    ('scan_frame_id', 'base_scan', 'Frame of the laser scans (nav2_bringup passes it too).'),
)
RENAMED = {'update_duration': 'dt', 'enable_stamped_cmd_vel': 'cmd_vel_stamped'}
OURS = {spec.name for spec in SIMULATOR_SPECS} | {'use_sim_time'}


def loopback_parameters(params_file):
    """Return the ros__parameters of the loopback_simulator section of a parameter file."""
    return section_parameters(params_file, NODE_NAME)


def translate(parameters):
    """Return (our parameters, the loopback's names we have no use for) of a section."""
    ours, unused = {}, []
    for name, value in parameters.items():
        name = RENAMED.get(name, name)
        if name in OURS:
            ours[name] = float(value) if name == 'dt' else value
        else:
            unused.append(name)
    return ours, sorted(unused)


def plan(values, share):
    """Return the node to start, as keyword arguments of launch_ros.actions.Node."""
    params_file = values['params_file'] or os.path.join(share, 'config', 'nav2_loopback.yaml')
    ours, _ = translate(loopback_parameters(params_file))
    ours.setdefault('publish_clock', True)  # the loopback's default: it owns the clock
    ours.update(use_sim_time=True, scan_frame_id=values['scan_frame_id'],
                map_topic=ours.get('map_topic') or '/map')
    return [{'package': PACKAGE, 'executable': 'simulator', 'name': NODE_NAME,
             'output': 'screen', 'parameters': [ours]}]
