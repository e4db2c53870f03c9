"""ament_flake8 over the package, the tests and the benchmarks (ROS 2 style: 99 columns)."""

import os

from ament_flake8.main import main_with_errors
from conftest import REPO
import pytest

SOURCES = [os.path.join(REPO, name) for name in
           ('mobile_robot_kinematics', 'test', 'bench', 'setup.py')]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    """Report every style error and fail on any."""
    rc, errors = main_with_errors(argv=SOURCES)
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
