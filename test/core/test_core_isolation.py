"""The core modules load only the standard library and numpy: never rclpy or messages."""

import json
import os
import subprocess
import sys

from helpers import INSTALL


def core_modules():
    """Return every module under mobile_robot_kinematics.core, found by walking the package."""
    import pkgutil
    import mobile_robot_kinematics.core as core
    return sorted(f'{core.__name__}.{info.name}'
                  for info in pkgutil.walk_packages(core.__path__) if not info.ispkg)


def _modules_after(statements):
    code = f'import json, sys\n{statements}\nprint(json.dumps(sorted(sys.modules)))\n'
    # from the install folder, so that the installed package is imported (not the source tree)
    out = subprocess.run([sys.executable, '-c', code], check=True, capture_output=True,
                         text=True, env=os.environ.copy(), timeout=60, cwd=INSTALL).stdout
    return {name.split('.')[0] for name in json.loads(out)}


def test_core_never_loads_rclpy_or_messages():
    """Import every core module in a fresh interpreter; only stdlib and numpy get added."""
    baseline = _modules_after('pass')
    modules = core_modules()
    assert len(modules) >= 12 and 'mobile_robot_kinematics.core.tracker' in modules
    roots = _modules_after('\n'.join(f'import {name}' for name in modules))
    added = roots - baseline
    forbidden = {'rclpy', 'geometry_msgs', 'nav_msgs', 'std_msgs', 'std_srvs', 'rosidl_parser',
                 'matplotlib', 'rcl_interfaces', 'builtin_interfaces'}
    assert not added & forbidden, f'core imported {sorted(added & forbidden)}'
    others = {name for name in added - set(sys.stdlib_module_names) - {'numpy'}
              if not name.startswith('_') and name != 'mobile_robot_kinematics'}
    assert not others, f'core imported more than numpy: {sorted(others)}'
    assert 'numpy' in added


def test_tests_run_against_the_installed_package():
    """The package under test is the colcon-installed one, as ros2 run would load it."""
    import mobile_robot_kinematics
    assert os.path.realpath(mobile_robot_kinematics.__file__).startswith(
        os.path.realpath(INSTALL)), mobile_robot_kinematics.__file__
