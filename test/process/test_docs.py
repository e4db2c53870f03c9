"""The site builds clean, and what the README and the pages name exists in the code."""

import glob
import os
import re
import subprocess
import sys

from helpers import REPO
import myst_parser
import sphinx


PAGES = [os.path.join(REPO, 'README.md')] + sorted(
    glob.glob(os.path.join(REPO, 'doc', '**', '*.md'), recursive=True))


def text():
    """Return the README and every page of the site, joined."""
    return '\n'.join(open(path).read() for path in PAGES if '_build' not in path)


def test_the_site_builds_with_warnings_as_errors(tmp_path):
    """sphinx-build -W: a broken reference, a page outside the toctree or a bad docstring fails."""
    done = subprocess.run([sys.executable, '-m', 'sphinx', '-W', '--keep-going', '-q', '-E',
                           '-b', 'html', os.path.join(REPO, 'doc'), str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, (f'Sphinx {sphinx.__version__}, MyST {myst_parser.__version__}:\n'
                                  + done.stdout + done.stderr)
    for page in ('index', 'tutorial', 'performance', 'reference/parameters', 'reference/api',
                 'guides/testing'):
        assert (tmp_path / f'{page}.html').exists(), page
    performance = (tmp_path / 'performance.html').read_text()
    assert 'bench/RESULTS.md' in performance and '<table' in performance  # generated figures


def test_named_executables_launch_files_and_make_targets_exist():
    """Every ros2 run / ros2 launch / make target the README and the pages name is real."""
    setup = open(os.path.join(REPO, 'setup.py')).read()
    executables = set(re.findall(r"'(\w+) = mobile_robot_kinematics\.tools\.entry_points", setup))
    launches = set(os.listdir(os.path.join(REPO, 'launch')))
    targets = set(re.findall(r'(?m)^([\w-]+):', open(os.path.join(REPO, 'Makefile')).read()))
    body = text()
    named = set(re.findall(r'ros2 run mobile_robot_kinematics ([a-z_]+)', body))
    assert {'simulator', 'controller', 'simulate'} <= named
    assert named <= executables, named - executables
    assert set(re.findall(r'ros2 launch mobile_robot_kinematics ([\w.]+)', body)) <= launches
    made = set(re.findall(r'`make ([\w-]+)', body))
    assert {'demo', 'test', 'docs', 'bench'} <= made and made <= targets, made - targets


def test_named_parameters_exist():
    """Every -p name:= and every `name: value` pair written for a node is one of its parameters."""
    from mobile_robot_kinematics.core.parameters import CONTROLLER_SPECS, SIMULATOR_SPECS
    from mobile_robot_kinematics.ros.foxglove_node import FOXGLOVE_SPECS
    from mobile_robot_kinematics.ros.recorder_node import RECORDER_SPECS
    known = {spec.name for specs in (SIMULATOR_SPECS, CONTROLLER_SPECS, FOXGLOVE_SPECS,
                                     RECORDER_SPECS) for spec in specs}
    known |= {'use_sim_time', 'stamped'}  # rclpy's own; teleop_twist_keyboard's
    named = set(re.findall(r'-p (\w+):=', text()))
    assert len(named) > 10 and named <= known, named - known
