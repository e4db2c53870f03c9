"""ament_pep257 docstring checks over the package, the tests and the benchmarks."""

import os

from ament_pep257.main import main
from helpers import REPO
import pytest


SOURCES = [os.path.join(REPO, name) for name in
           ('mobile_robot_kinematics', 'test', 'bench', 'examples', 'launch', 'setup.py',
            'doc')]


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    """Fail on any docstring style error."""
    rc = main(argv=SOURCES)
    assert rc == 0, 'Found code style errors / warnings'
