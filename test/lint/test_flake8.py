"""ament_flake8 over the package, the tests and the benchmarks (ROS 2 style: 99 columns)."""

import os

from ament_flake8 import main as ament_flake8
from ament_flake8.main import main_with_errors
from helpers import REPO
import pytest


SOURCES = [os.path.join(REPO, name) for name in
           ('mobile_robot_kinematics', 'test', 'bench', 'examples', 'launch', 'setup.py', 'doc')]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(tmp_path):
    """Report every style error and fail on any (ament's configuration, in one process)."""
    # flake8 forks workers by default, and a fork after rclpy's threads started can hang.
    ament_config = os.path.join(os.path.dirname(ament_flake8.__file__), 'configuration',
                                'ament_flake8.ini')
    config = tmp_path / 'flake8.ini'
    with open(ament_config) as stream:
        config.write_text(stream.read().rstrip() + '\njobs = 1\n')
    rc, errors = main_with_errors(argv=['--config', str(config)] + SOURCES)
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
